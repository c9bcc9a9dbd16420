"""Reading and writing: strict YAML helpers and the .npz artifacts."""
