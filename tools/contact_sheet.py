#!/usr/bin/env python3
"""Screenshots of the viewer checks as one picture: a row per log, a column per moment.

    python3 tools/contact_sheet.py OUT.png WIDTH ROW_LABEL=IMG,IMG,IMG [ROW_LABEL=...]

scales each screenshot to WIDTH pixels wide and writes the grid with each row's label above
it (Pillow). `make viewer-figures` makes docs/figures/foxglove_views.png and
rerun_views.png with it from the screenshots of `make test-viewers`.
"""

import sys

from PIL import Image, ImageDraw


def main():
    out, width = sys.argv[1], int(sys.argv[2])
    rows = []
    for arg in sys.argv[3:]:
        label, files = arg.split("=", 1)
        rows.append((label, [Image.open(f).convert("RGB") for f in files.split(",")]))
    cols = max(len(r[1]) for r in rows)
    h = max(round(im.height * width / im.width) for _, ims in rows for im in ims)
    band = 22
    sheet = Image.new("RGB", (cols * width, len(rows) * (h + band)), "white")
    draw = ImageDraw.Draw(sheet)
    for i, (label, ims) in enumerate(rows):
        y = i * (h + band)
        draw.text((6, y + 5), label, fill="black")
        for j, im in enumerate(ims):
            sheet.paste(im.resize((width, round(im.height * width / im.width)), Image.LANCZOS), (j * width, y + band))
    sheet.save(out, optimize=True)
    print(f"{out}: {len(rows)} rows x {cols} columns, {sheet.width} x {sheet.height}")


if __name__ == "__main__":
    main()
