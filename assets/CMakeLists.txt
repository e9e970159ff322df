# Asset generator
