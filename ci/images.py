"""Reading renders as linear Rec.709 float images for comparison.

The one reader lives in `tracer.image` (the renderer writes and reads its own
images there too); the comparison code uses it under the names below.
"""

from tracer.image import LINEAR, ImageError as ImageReadError, read_image as read_linear

__all__ = ["ImageReadError", "LINEAR", "read_linear"]
