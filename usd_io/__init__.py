"""USD stage -> tracer scene. Knows USD; knows nothing of kernels or POV-Ray."""
