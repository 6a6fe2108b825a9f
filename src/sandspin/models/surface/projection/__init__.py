"""The projection rule (the default 2D rule): its options, its state and stepping (``rule``), its kernels."""
