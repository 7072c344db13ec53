"""Draw a system's block diagram (SVG) from the geometry in its SSD.

Blocks come from ElementGeometry, ports from ConnectorGeometry (array elements such as
zmp_preview[1..100] are drawn as one port), wires from the connections, with the waypoints
of ConnectionGeometry where given (our feedback wires run below the blocks).
"""

from __future__ import annotations

from html import escape
from pathlib import Path

from lxml import etree

from orchestrator.errors import SystemProblems
from orchestrator.paths import replace_whole
from orchestrator.ssd_xml import NS, read_ssd_xml

SCALE, MARGIN = 7.0, 40.0


def _base(name: str) -> str:
    return name.split("[")[0]


def write_diagram(system: str | Path, target: str | Path) -> None:
    """Write target (SVG) for the system file (.ssd or .ssp). Only SVG is written: any other
    suffix is refused (ValueError) rather than written as SVG under a wrong name."""
    if Path(target).suffix.lower() != ".svg":
        raise ValueError(f"{target}: the diagram is written as SVG only; give a .svg output "
                         "(convert it with e.g. rsvg-convert or Inkscape for other formats)")
    root = read_ssd_xml(system).getroot()
    try:
        svg = _svg(root)
    except (TypeError, ValueError, AttributeError) as e:  # an attribute missing or no number
        raise SystemProblems([f"{system}: cannot draw the diagram: the SSD's geometry is "
                              f"incomplete ({e})"]) from None
    with replace_whole(target) as tmp:  # whole or not at all
        tmp.write_text(svg)


def _svg(root: etree._Element) -> str:
    """The SVG text of the diagram of the SSD at root."""
    sys_el = root.find("ssd:System", NS)
    if sys_el is None:
        raise ValueError("no System element")
    blocks, ports = {}, {}
    for comp in sys_el.findall("ssd:Elements/ssd:Component", NS):
        g = comp.find("ssd:ElementGeometry", NS)
        if g is None:
            raise ValueError(f"component {comp.get('name')}: no ElementGeometry")
        x1, y1, x2, y2 = (float(g.get(k)) for k in ("x1", "y1", "x2", "y2"))
        name = comp.get("name")
        blocks[name] = (min(x1, x2), min(y1, y2), max(x1, x2), max(y1, y2),
                        Path(comp.get("source", "")).stem)
        for c in comp.findall("ssd:Connectors/ssd:Connector", NS):
            cg = c.find("ssd:ConnectorGeometry", NS)
            if cg is None:
                continue
            px = x1 + float(cg.get("x")) * (x2 - x1)
            py = y1 + float(cg.get("y")) * (y2 - y1)
            key = (name, _base(c.get("name")))
            count = ports.get(key, (0, 0, "", 0))[3] + 1
            ports[key] = (px, py, c.get("kind"), count)
    wires = {}
    for c in sys_el.findall("ssd:Connections/ssd:Connection", NS):
        key = (c.get("startElement"), _base(c.get("startConnector")),
               c.get("endElement"), _base(c.get("endConnector")))
        geom = c.find("ssd:ConnectionGeometry", NS)
        points = []
        if geom is not None:
            xs = [float(v) for v in geom.get("pointsX").split()]
            ys = [float(v) for v in geom.get("pointsY").split()]
            points = list(zip(xs, ys, strict=True))
        wires.setdefault(key, points)

    if not blocks:
        raise ValueError("no components")
    xs = [v for b in blocks.values() for v in (b[0], b[2])]
    ys = [v for b in blocks.values() for v in (b[1], b[3])]
    ys += [p[1] for pts in wires.values() for p in pts]
    xs += [p[0] for pts in wires.values() for p in pts]
    x0, y_top = min(xs), max(ys)
    width = (max(xs) - x0) * SCALE + 2 * MARGIN + 160
    height = (y_top - min(ys)) * SCALE + 2 * MARGIN

    def tx(x: float) -> float:
        return MARGIN + 80 + (x - x0) * SCALE

    def ty(y: float) -> float:
        return MARGIN + (y_top - y) * SCALE

    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0f}" height="{height:.0f}" '
           f'font-family="Helvetica, Arial, sans-serif" font-size="9">',
           '<defs><marker id="arrow" markerWidth="8" markerHeight="8" refX="7" refY="4" '
           'orient="auto"><path d="M0,0 L8,4 L0,8 z" fill="#333"/></marker></defs>',
           f'<rect width="{width:.0f}" height="{height:.0f}" fill="white"/>']
    lanes: dict[tuple[str, str], int] = {}
    for (a, pa, b, pb), points in wires.items():
        if (a, pa) not in ports or (b, pb) not in ports:
            continue
        sx, sy = ports[(a, pa)][:2]
        ex, ey = ports[(b, pb)][:2]
        feedback = ex < sx  # a wire running back against the flow
        if not points:  # orthogonal route through the gap, one lane per wire
            lane = lanes[(a, b)] = lanes.get((a, b), -1) + 1
            mid = sx + (ex - sx) * (0.3 + 0.15 * (lane % 4))
            points = [(mid, sy), (mid, ey)]
        path = [(sx, sy), *points, (ex, ey)]
        d = " ".join(f"{tx(x):.1f},{ty(y):.1f}" for x, y in path)
        color = "#b03030" if feedback else "#333"
        out.append(f'<polyline points="{d}" fill="none" stroke="{color}" stroke-width="1" '
                   f'marker-end="url(#arrow)"/>')
    for name, (x1, y1, x2, y2, model) in blocks.items():
        out.append(f'<rect x="{tx(x1):.1f}" y="{ty(y2):.1f}" width="{(x2 - x1) * SCALE:.1f}" '
                   f'height="{(y2 - y1) * SCALE:.1f}" rx="4" fill="#eef3fb" stroke="#2a4d8f" '
                   'stroke-width="1.5"/>')
        cx = tx((x1 + x2) / 2)
        out.append(f'<text x="{cx:.1f}" y="{ty(y2) - 6:.1f}" text-anchor="middle" '
                   f'font-size="12" font-weight="bold">{escape(name)}</text>')
        out.append(f'<text x="{cx:.1f}" y="{ty(y1) + 13:.1f}" text-anchor="middle" '
                   f'font-size="10" font-style="italic" fill="#2a4d8f">{escape(model)}</text>')
    for (_, base), (px, py, kind, count) in ports.items():
        label = f"{base}[1..{count}]" if count > 1 else base
        inside = 5 if kind == "input" else -5
        anchor = "start" if kind == "input" else "end"
        out.append(f'<circle cx="{tx(px):.1f}" cy="{ty(py):.1f}" r="2" fill="#2a4d8f"/>')
        out.append(f'<text x="{tx(px) + inside:.1f}" y="{ty(py) + 3:.1f}" '
                   f'text-anchor="{anchor}">{escape(label)}</text>')
    out.append("</svg>")
    return "\n".join(out) + "\n"
