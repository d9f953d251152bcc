"""Generate the example meshes of studies/mesh-*.toml with the gmsh Python package (pip install
gmsh). The .msh files are committed; run this script from anywhere to make them again:

    python3 studies/meshes/make_meshes.py

The finer crest-aligned meshes of the convergence study (issue 30; too large to commit) are
made on demand, into a folder of your choice:

    python3 studies/meshes/make_meshes.py --aligned 2 1.4 1 --out outputs/meshes

writes outputs/meshes/shear-aligned-2mm.msh, -1.4mm.msh and -1mm.msh (sizes in mm);
--structured 2 writes shear-structured-2mm.msh, the built-in 190 x 64 mesh in its node order.

- shear-10mm.msh, shear-10mm-binary.msh: the sheared sheet (380 x 128 mm) on the built-in
  38 x 13 structured mesh, nodes and quadrilaterals in the built-in order (node (i, j) is
  number j*(nx+1) + i + 1), as ASCII and as binary MSH 4.1. With the supports of
  studies/mesh-shear-structured.toml they reproduce scene = "shear" exactly.
- shear-unstructured-4mm.msh: the sheet meshed by gmsh's Frontal-Delaunay for quads with
  recombination into quadrilaterals only (about 4 mm).
Physical groups: "bottom" (y = 0), "top" (y = 128, the moved edge), "sheet" (the surface).
- shear-aligned-4mm.msh: the sheet with the mesh lines of its central region along the
  wrinkles (45 degrees): a structured parallelogram grid between the two 45-degree lines from
  the bottom corners, unstructured quadrilaterals in the two end triangles; about 4 mm.
- square-10mm.msh: the corner-loaded square of Wong & Pellegrino's second experiment, a
  500 x 500 mm sheet whose corners are cut at 45 degrees (20 mm along each side) where the
  corner loads act; about 10 mm quadrilaterals. Groups: "c1" ... "c4" (the cut edges at
  (0, 0), (500, 0), (500, 500), (0, 500)), "centre" and "east" (nodes at (250, 250) and
  (375, 250), which hold the in-plane rigid-body motion), "sheet".
- scordelis-lo-16.msh: a quarter of the Scordelis-Lo roof (MacNeal & Harder 1985): the
  cylinder of radius 25 about the x axis, x in [0, 25], 0 to 40 degrees from the crown,
  16 x 16 quadrilaterals in the order of the built-in verification row. Groups: "diaphragm"
  (x = 0), "midspan" (x = 25), "crown" (the symmetry line at y = 0), "roof".
"""
import math
import os

import gmsh

HERE = os.path.dirname(os.path.abspath(__file__))
LX, LY = 380.0, 128.0


def quadrilaterals(size: float) -> None:
    """Frontal-Delaunay for quads, recombined; the subdivision makes every element a
    quadrilateral and halves the size, so mesh at twice the target."""
    gmsh.option.setNumber("Mesh.Algorithm", 8)
    gmsh.option.setNumber("Mesh.RecombineAll", 1)
    gmsh.option.setNumber("Mesh.SubdivisionAlgorithm", 1)
    gmsh.option.setNumber("Mesh.MeshSizeMin", 2 * size)
    gmsh.option.setNumber("Mesh.MeshSizeMax", 2 * size)


def structured(name: str, nx: int, ny: int, binary: bool = False, folder: str = HERE) -> None:
    gmsh.model.add(name)
    sheet = gmsh.model.addDiscreteEntity(2)
    bottom = gmsh.model.addDiscreteEntity(1)
    top = gmsh.model.addDiscreteEntity(1)
    node = lambda i, j: j * (nx + 1) + i + 1
    tags, coords = [], []
    for j in range(ny + 1):
        for i in range(nx + 1):
            tags.append(node(i, j))
            coords += [i * LX / nx, j * LY / ny, 0.0]
    gmsh.model.mesh.addNodes(2, sheet, tags, coords)
    quads = [n for j in range(ny) for i in range(nx) for n in (node(i, j), node(i + 1, j), node(i + 1, j + 1), node(i, j + 1))]
    gmsh.model.mesh.addElementsByType(sheet, 3, list(range(1, nx * ny + 1)), quads)
    first = nx * ny + 1
    for entity, j in ((bottom, 0), (top, ny)):
        lines = [n for i in range(nx) for n in (node(i, j), node(i + 1, j))]
        gmsh.model.mesh.addElementsByType(entity, 1, list(range(first, first + nx)), lines)
        first += nx
    gmsh.model.addPhysicalGroup(1, [bottom], name="bottom")
    gmsh.model.addPhysicalGroup(1, [top], name="top")
    gmsh.model.addPhysicalGroup(2, [sheet], name="sheet")
    gmsh.option.setNumber("Mesh.Binary", 1 if binary else 0)
    gmsh.write(os.path.join(folder, name + ".msh"))
    gmsh.model.remove()


def unstructured(name: str, size: float) -> None:
    gmsh.model.add(name)
    gmsh.model.occ.addRectangle(0, 0, 0, LX, LY)
    gmsh.model.occ.synchronize()
    quadrilaterals(size)
    gmsh.model.mesh.generate(2)
    curves = {"bottom": [], "top": []}
    for dim, tag in gmsh.model.getEntities(1):
        x0, y0, _, x1, y1, _ = gmsh.model.getBoundingBox(dim, tag)
        if abs(y0) < 1e-6 and abs(y1) < 1e-6:
            curves["bottom"].append(tag)
        elif abs(y0 - LY) < 1e-6 and abs(y1 - LY) < 1e-6:
            curves["top"].append(tag)
    for group, tags in curves.items():
        gmsh.model.addPhysicalGroup(1, tags, name=group)
    gmsh.model.addPhysicalGroup(2, [t for _, t in gmsh.model.getEntities(2)], name="sheet")
    gmsh.option.setNumber("Mesh.Binary", 0)
    gmsh.write(os.path.join(HERE, name + ".msh"))
    gmsh.model.remove()


def aligned(name: str, size: float, folder: str = HERE) -> None:
    """The sheet with its central region meshed along the wrinkles: the parallelogram
    (0, 0), (LX - LY, 0), (LX, LY), (LY, LY) as a structured grid of parallelograms whose edges
    run along x and at 45 degrees (the crests' direction), the two end triangles as
    unstructured quadrilaterals conforming to it."""
    gmsh.model.add(name)
    occ = gmsh.model.occ
    p = [occ.addPoint(x, y, 0) for x, y in ((0, 0), (LX - LY, 0), (LX, 0), (LX, LY), (LY, LY), (0, LY))]
    line = lambda a, b: occ.addLine(p[a], p[b])
    bottom_left, bottom_right, right, top_right, top_left, left = line(0, 1), line(1, 2), line(2, 3), line(3, 4), line(4, 5), line(5, 0)
    diagonal_left, diagonal_right = line(0, 4), line(1, 3)
    middle = occ.addPlaneSurface([occ.addCurveLoop([bottom_left, diagonal_right, top_right, -diagonal_left])])
    end_left = occ.addPlaneSurface([occ.addCurveLoop([diagonal_left, top_left, left])])
    end_right = occ.addPlaneSurface([occ.addCurveLoop([bottom_right, right, -diagonal_right])])
    occ.synchronize()
    # The structured part: n along x, m along the 45-degree sides (before the subdivision).
    n, m = round((LX - LY) / (2 * size)), round(LY * math.sqrt(2) / (2 * size))
    for c, k in ((bottom_left, n), (top_right, n), (diagonal_left, m), (diagonal_right, m)):
        gmsh.model.mesh.setTransfiniteCurve(c, k + 1)
    gmsh.model.mesh.setTransfiniteSurface(middle, cornerTags=[p[0], p[1], p[3], p[4]])
    quadrilaterals(size)
    gmsh.model.mesh.generate(2)
    gmsh.model.addPhysicalGroup(1, [bottom_left, bottom_right], name="bottom")
    gmsh.model.addPhysicalGroup(1, [top_right, top_left], name="top")
    gmsh.model.addPhysicalGroup(2, [middle, end_left, end_right], name="sheet")
    gmsh.option.setNumber("Mesh.Binary", 0)
    gmsh.write(os.path.join(folder, name + ".msh"))
    gmsh.model.remove()


def corner_square(name: str, size: float, side: float = 500.0, cut: float = 20.0) -> None:
    gmsh.model.add(name)
    occ = gmsh.model.occ
    corners = [(cut, 0), (side - cut, 0), (side, cut), (side, side - cut), (side - cut, side), (cut, side), (0, side - cut), (0, cut)]
    points = [occ.addPoint(x, y, 0) for x, y in corners]
    lines = [occ.addLine(points[i], points[(i + 1) % 8]) for i in range(8)]
    surface = occ.addPlaneSurface([occ.addCurveLoop(lines)])
    centre = occ.addPoint(side / 2, side / 2, 0)
    east = occ.addPoint(3 * side / 4, side / 2, 0)
    occ.synchronize()
    gmsh.model.mesh.embed(0, [centre, east], 2, surface)
    quadrilaterals(size)
    gmsh.model.mesh.generate(2)
    # The cut edges are lines 8 (at (0, 0)), 2, 4 and 6, counter-clockwise from (0, 0).
    for group, line in (("c1", lines[7]), ("c2", lines[1]), ("c3", lines[3]), ("c4", lines[5])):
        gmsh.model.addPhysicalGroup(1, [line], name=group)
    gmsh.model.addPhysicalGroup(0, [centre], name="centre")
    gmsh.model.addPhysicalGroup(0, [east], name="east")
    gmsh.model.addPhysicalGroup(2, [surface], name="sheet")
    gmsh.option.setNumber("Mesh.Binary", 0)
    gmsh.write(os.path.join(HERE, name + ".msh"))
    gmsh.model.remove()


def scordelis_lo(name: str, n: int, r: float = 25.0, half_length: float = 25.0, angle: float = 40.0) -> None:
    gmsh.model.add(name)
    roof = gmsh.model.addDiscreteEntity(2)
    edges = {k: gmsh.model.addDiscreteEntity(1) for k in ("diaphragm", "midspan", "crown")}
    node = lambda i, j: j * (n + 1) + i + 1
    tags, coords = [], []
    for j in range(n + 1):
        t = math.radians(angle) * j / n
        for i in range(n + 1):
            tags.append(node(i, j))
            coords += [half_length * i / n, r * math.sin(t), r * math.cos(t)]
    gmsh.model.mesh.addNodes(2, roof, tags, coords)
    # (i, j), (i+1, j), (i+1, j+1), (i, j+1): the outward normal, as the built-in panel.
    quads = [k for j in range(n) for i in range(n) for k in (node(i, j), node(i + 1, j), node(i + 1, j + 1), node(i, j + 1))]
    gmsh.model.mesh.addElementsByType(roof, 3, list(range(1, n * n + 1)), quads)
    first = n * n + 1
    lines = {
        "diaphragm": [k for j in range(n) for k in (node(0, j), node(0, j + 1))],
        "midspan": [k for j in range(n) for k in (node(n, j), node(n, j + 1))],
        "crown": [k for i in range(n) for k in (node(i, 0), node(i + 1, 0))],
    }
    for group, conn in lines.items():
        gmsh.model.mesh.addElementsByType(edges[group], 1, list(range(first, first + n)), conn)
        first += n
        gmsh.model.addPhysicalGroup(1, [edges[group]], name=group)
    gmsh.model.addPhysicalGroup(2, [roof], name="roof")
    gmsh.option.setNumber("Mesh.Binary", 0)
    gmsh.write(os.path.join(HERE, name + ".msh"))
    gmsh.model.remove()


def size_name(size: float) -> str:
    """2.0 -> '2mm', 1.4 -> '1.4mm'."""
    return f"{size:g}mm"


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--aligned", type=float, nargs="+", metavar="MM", help="only the crest-aligned sheet at these element sizes (mm)")
    parser.add_argument("--structured", type=float, nargs="+", metavar="MM", help="only the built-in structured sheet (its node order) at these element sizes (mm)")
    parser.add_argument("--out", default=HERE, help="folder for --aligned and --structured meshes (default: this folder)")
    args = parser.parse_args()
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    if args.aligned or args.structured:
        os.makedirs(args.out, exist_ok=True)
        for size in args.aligned or []:
            aligned("shear-aligned-" + size_name(size), size, args.out)
        for size in args.structured or []:
            structured("shear-structured-" + size_name(size), round(LX / size), round(LY / size), folder=args.out)
        gmsh.finalize()
        raise SystemExit(0)
    structured("shear-10mm", 38, 13)
    structured("shear-10mm-binary", 38, 13, binary=True)
    unstructured("shear-unstructured-4mm", 4.0)
    aligned("shear-aligned-4mm", 4.0)
    corner_square("square-10mm", 10.0)
    scordelis_lo("scordelis-lo-16", 16)
    gmsh.finalize()
