"""Text and legend panels rendered to PNG with Pillow, shown as textured planes in front of the camera.

The panels are ordinary meshcat objects, so they appear the same on the live server and in
the static page, and the step label changes with the animation like any other object.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

from PIL import Image, ImageDraw, ImageFont

from inchworm.dsl.physics import CAPACITY
from inchworm.viewer import palette
from inchworm.viewer.palette import Style

TEXT_RGB = (31, 35, 40)
PANEL_RGBA = (255, 255, 255, 215)
FONT_SIZE = 22
PAD = 10
ROW_GAP = 6
SCALE_WIDTH = 450  # pixels of the utilisation scale: 300 per 100 %, 15 per colour step
MARK = 9  # height of the peak's marker above the scale


@dataclass(frozen=True)
class Panel:
    """A text panel rendered to PNG, with its size in pixels."""

    png: bytes
    width: int  # pixels
    height: int
    text: tuple[str, ...] = ()  # the lines written on it (a legend: its labels)


@lru_cache(maxsize=4)
def _font(size: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    return ImageFont.load_default(size=size)


def _png(image: Image.Image, text: Sequence[str]) -> Panel:
    buffer = io.BytesIO()
    image.save(buffer, format="PNG")
    return Panel(buffer.getvalue(), image.width, image.height, tuple(text))


def _canvas(width: int, height: int) -> tuple[Image.Image, ImageDraw.ImageDraw]:
    image = Image.new("RGBA", (width, height), (0, 0, 0, 0))
    draw = ImageDraw.Draw(image)
    draw.rounded_rectangle((0, 0, width - 1, height - 1), radius=8, fill=PANEL_RGBA)
    return image, draw


def text_panel(lines: Sequence[str], size: int = FONT_SIZE) -> Panel:
    """Lines of text on a rounded, slightly translucent white panel."""
    font = _font(size)
    line_height = size + ROW_GAP
    width = max(int(font.getlength(line)) for line in lines) + 2 * PAD
    image, draw = _canvas(width, line_height * len(lines) - ROW_GAP + 2 * PAD)
    for row, line in enumerate(lines):
        draw.text((PAD, PAD + row * line_height), line, font=font, fill=TEXT_RGB)
    return _png(image, lines)


def legend_panel(styles: Sequence[Style], columns: int = 4, size: int = FONT_SIZE - 4) -> Panel:
    """A colour swatch and the name of each style, in rows of ``columns`` entries."""
    font = _font(size)
    swatch = size
    cell = max(int(font.getlength(s.label)) for s in styles) + swatch + 3 * PAD
    rows = -(-len(styles) // columns)
    line_height = size + ROW_GAP
    image, draw = _canvas(cell * min(columns, len(styles)) + PAD, rows * line_height - ROW_GAP + 2 * PAD)
    for index, style in enumerate(styles):
        x = PAD + (index % columns) * cell
        y = PAD + (index // columns) * line_height
        colour = tuple(round(255 * c) for c in style.rgb)
        box = (x, y + 1, x + swatch, y + swatch)
        if style.lines:
            draw.rectangle(box, outline=(*colour, 255), width=3)
        else:
            draw.rectangle(box, fill=(*colour, round(255 * max(style.opacity, 0.45))), outline=(60, 60, 60, 255))
        draw.text((x + swatch + PAD, y), style.label, font=font, fill=TEXT_RGB)
    return _png(image, [s.label for s in styles])


def utilisation_panel(peak: float, lines: Sequence[str], size: int = FONT_SIZE - 4) -> Panel:
    """The colour scale of connector utilisation (0 to 150 %, ticks every 50 %), a marker at ``peak``, and
    ``lines`` under it."""
    font = _font(size)
    caption = "connector utilisation"
    verdict = f"peak {peak * 100:.0f} %" + (" · over capacity" if peak > CAPACITY else "")
    left = PAD + int(font.getlength(caption)) + 2 * PAD
    top_row = left + SCALE_WIDTH + 2 * PAD + int(font.getlength(verdict)) + PAD
    line_height = size + ROW_GAP
    width = max([top_row] + [int(font.getlength(line)) + 2 * PAD for line in lines])
    scale_top = PAD + MARK
    ticks_y = scale_top + size + 3
    height = ticks_y + 6 + line_height * (1 + len(lines)) - ROW_GAP + PAD
    image, draw = _canvas(width, height)
    draw.text((PAD, scale_top), caption, font=font, fill=TEXT_RGB)
    top = palette.UTILISATION_TOP
    for column in range(SCALE_WIDTH):
        level = palette.utilisation_level((column + 0.5) / SCALE_WIDTH * top)
        colour = tuple(round(255 * c) for c in palette.level_rgb(level))
        draw.line((left + column, scale_top, left + column, scale_top + size - 1), fill=(*colour, 255))
    draw.rectangle((left - 1, scale_top - 1, left + SCALE_WIDTH, scale_top + size), outline=(60, 60, 60, 255))
    for tick in palette.UTILISATION_TICKS:
        x = left + round(tick / top * (SCALE_WIDTH - 1))
        draw.line((x, scale_top + size, x, ticks_y + 3), fill=TEXT_RGB, width=2)
        text = f"{tick * 100:.0f} %"
        draw.text((x - font.getlength(text) / 2, ticks_y + 6), text, font=font, fill=TEXT_RGB)
    x = left + round(min(max(peak, 0.0), top) / top * (SCALE_WIDTH - 1))
    draw.polygon([(x - MARK, scale_top - MARK - 1), (x + MARK, scale_top - MARK - 1), (x, scale_top + 2)],
                 fill=TEXT_RGB)
    draw.text((left + SCALE_WIDTH + 2 * PAD, scale_top), verdict, font=font, fill=TEXT_RGB)
    for row, line in enumerate(lines):
        draw.text((PAD, ticks_y + 6 + line_height * (row + 1)), line, font=font, fill=TEXT_RGB)
    return _png(image, [caption, verdict, *lines])
