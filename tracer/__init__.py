"""The scene model and the Numba Whitted renderer. Imports nothing else of Whitted, and no USD."""
