"""The ``humo`` command line: one click command per stage, each parsing its input, calling
one library function and saving one artifact."""
