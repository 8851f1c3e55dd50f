"""Pictures the add-on draws (the graph's histogram, the Augment section's thumbnails) as
Blender Images packed into the .blend, and back as pixels or PNG files."""

import bpy
import numpy as np

from . import native


def store_image(rgba, image, name):
    """Write ``rgba`` (height, width, 4; top row first) into ``image`` (made when None or its
    size differs) and pack it so it is saved with the .blend; returns the Image."""
    height, width = rgba.shape[:2]
    if image is None or tuple(image.size) != (width, height):
        image = bpy.data.images.new(name, width, height, alpha=True)
    flat = np.ascontiguousarray(rgba[::-1], dtype=np.float32).ravel()  # Blender: bottom row first
    image.pixels.foreach_set(flat)
    image.pack()
    image.update()
    # The panel shows the preview: make it the full picture, not a square thumbnail.
    preview = image.preview_ensure()
    preview.image_size = (width, height)
    preview.image_pixels_float.foreach_set(flat)
    return image


def image_rgba(image):
    """An Image's pixels as float32 (height, width, 4), top row first."""
    width, height = image.size
    flat = np.empty(width * height * 4, dtype=np.float32)
    image.pixels.foreach_get(flat)
    return flat.reshape(height, width, 4)[::-1]


def write_png(path, rgba):
    """Write ``rgba`` (height, width, 4, floats 0..1, top row first) as an 8-bit RGBA PNG
    through the library's codec: one IDAT chunk, filter type 0 on every row, so the file holds
    the pixels as they are (Blender's own ``Image.save`` filters rows and splits the data over
    several chunks)."""
    data = np.clip(np.round(np.asarray(rgba, dtype=np.float64) * 255.0), 0, 255).astype(np.uint8)
    native.augmg().images.write_rgba_png(path, data)
