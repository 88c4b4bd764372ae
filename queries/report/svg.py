"""An SVG plot of a report: the map's rooms, the reference boxes, the map's boxes and the matches between them.

Written directly (no plotting library): rooms in grey with their ids, reference boxes as dashed green outlines, map
objects in blue when right and red when wrong (distance criterion), a black line from each map object to the
reference object it matched. The map frame's y axis points up, so y is flipped into SVG's downward axis.
"""

from __future__ import annotations

from xml.sax.saxutils import escape

from kb.records import LayoutRecord
from queries.boxes import footprint
from queries.report.report import Report

WIDTH = 900
MARGIN = 30


def report_svg(report: Report, layout: LayoutRecord) -> str:
    """The plot as an SVG document."""
    points = [p for room in layout.rooms for p in room.polygon]
    shapes = [(e, footprint(e.object.box)) for e in report.objects]
    ref_shapes = [(e, footprint(e.reference.box)) for e in report.references]
    for _, shape in (*shapes, *ref_shapes):
        points += list(shape.exterior.coords)
    if not points:
        points = [(0.0, 0.0), (1.0, 1.0)]
    min_x, max_x = min(p[0] for p in points), max(p[0] for p in points)
    min_y, max_y = min(p[1] for p in points), max(p[1] for p in points)
    span = max(max_x - min_x, max_y - min_y, 1e-6)
    scale = (WIDTH - 2 * MARGIN) / span
    height = int((max_y - min_y) * scale + 2 * MARGIN + 40)

    def xy(x: float, y: float) -> str:
        return f"{MARGIN + (x - min_x) * scale:.1f},{MARGIN + (max_y - y) * scale:.1f}"

    def polygon(coords, style: str, title: str | None = None) -> str:  # type: ignore[no-untyped-def]
        points = " ".join(xy(x, y) for x, y in coords)
        if title is None:
            return f'<polygon points="{points}" {style}/>'
        return f'<polygon points="{points}" {style}><title>{escape(title)}</title></polygon>'

    d = report.distance
    title = (
        f"map {report.map_id} against {report.reference}: {d.right} right, {d.wrong} wrong, {d.undetected} undetected "
        f"(precision {_rate(d.precision)}, recall {_rate(d.recall)}, within {d.threshold:g} m)"
    )
    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{height}" viewBox="0 0 {WIDTH} {height}" font-family="sans-serif" font-size="11">',
        f"<title>{escape(title)}</title>",
        f'<rect width="{WIDTH}" height="{height}" fill="white"/>',
    ]
    for room in layout.rooms:
        parts.append(polygon(room.polygon, 'fill="#f2f2f2" stroke="#555" stroke-width="1.5"'))
        cx = sum(p[0] for p in room.polygon) / len(room.polygon)
        cy = sum(p[1] for p in room.polygon) / len(room.polygon)
        x, y = xy(cx, cy).split(",")
        parts.append(f'<text x="{x}" y="{y}" fill="#888" text-anchor="middle">{escape(room.id)}</text>')
    for entry, shape in ref_shapes:
        label = f"reference {entry.reference.id} ({entry.reference.category})"
        parts.append(polygon(shape.exterior.coords, 'fill="none" stroke="#2a9d2a" stroke-width="1.5" stroke-dasharray="4 2"', label))
    refs = {e.reference.id: e.reference for e in report.references}
    for entry, shape in shapes:
        colour = "#1f5fbf" if entry.match_distance is not None else "#d62728"
        label = f"object {entry.object.id} ({entry.object.category}, {entry.object.detections} detections)"
        parts.append(polygon(shape.exterior.coords, f'fill="{colour}" fill-opacity="0.35" stroke="{colour}"', label))
        matched = refs.get(entry.match_distance) if entry.match_distance is not None else None
        if matched is not None:
            a, b = xy(entry.object.box.x, entry.object.box.y).split(","), xy(matched.box.x, matched.box.y).split(",")
            parts.append(f'<line x1="{a[0]}" y1="{a[1]}" x2="{b[0]}" y2="{b[1]}" stroke="black" stroke-width="1"/>')
    legend_y = height - 15
    parts += [
        f'<text x="{MARGIN}" y="{legend_y - 14}">{escape(title)}</text>',
        f'<rect x="{MARGIN}" y="{legend_y - 8}" width="10" height="10" fill="#1f5fbf" fill-opacity="0.35" stroke="#1f5fbf"/>',
        f'<text x="{MARGIN + 14}" y="{legend_y + 1}">right</text>',
        f'<rect x="{MARGIN + 60}" y="{legend_y - 8}" width="10" height="10" fill="#d62728" fill-opacity="0.35" stroke="#d62728"/>',
        f'<text x="{MARGIN + 74}" y="{legend_y + 1}">wrong</text>',
        f'<rect x="{MARGIN + 125}" y="{legend_y - 8}" width="10" height="10" fill="none" stroke="#2a9d2a" stroke-dasharray="4 2"/>',
        f'<text x="{MARGIN + 139}" y="{legend_y + 1}">reference</text>',
        "</svg>",
    ]
    return "\n".join(parts) + "\n"


def _rate(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.0%}"
