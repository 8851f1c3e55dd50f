"""Pictures the add-on draws (the graph's histogram, the Augment section's thumbnails) as
Blender Images packed into the .blend, and back as pixels or PNG files."""

import struct
import zlib

import bpy
import numpy as np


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


def png_bytes(rgba):
    """An 8-bit RGBA PNG of ``rgba`` (height, width, 4, floats 0..1, top row first): one IDAT
    chunk, filter type 0 on every row, so the file holds the pixels as they are (Blender's own
    ``Image.save`` filters rows and splits the data over several chunks)."""
    height, width = rgba.shape[:2]
    data = np.clip(np.round(np.asarray(rgba, dtype=np.float64) * 255.0), 0, 255).astype(np.uint8)
    raw = np.zeros((height, 1 + 4 * width), dtype=np.uint8)  # filter byte 0 per row
    raw[:, 1:] = data.reshape(height, 4 * width)

    def chunk(kind, body):
        return (
            struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
        )

    header = struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw.tobytes(), 6))
        + chunk(b"IEND", b"")
    )


def write_png(path, rgba):
    """Write ``rgba`` as a PNG file."""
    with open(path, "wb") as f:
        f.write(png_bytes(rgba))
