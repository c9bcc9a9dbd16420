"""What people look at: BVH and glTF export, headless renders (PNG contact sheets, GIFs)."""
