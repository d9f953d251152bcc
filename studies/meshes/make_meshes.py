"""Generate the example meshes of studies/mesh-*.toml with the gmsh Python package (pip install
gmsh). The .msh files are committed; run this script from anywhere to make them again:

    python3 studies/meshes/make_meshes.py

- shear-10mm.msh, shear-10mm-binary.msh: the sheared sheet (380 x 128 mm) on the built-in
  38 x 13 structured mesh, nodes and quadrilaterals in the built-in order (node (i, j) is
  number j*(nx+1) + i + 1), as ASCII and as binary MSH 4.1. With the supports of
  studies/mesh-shear-structured.toml they reproduce scene = "shear" exactly.
- shear-4mm.msh: the same on the 95 x 32 mesh of the paper.
- shear-unstructured-4mm.msh: the sheet meshed by gmsh's Frontal-Delaunay for quads with
  recombination into quadrilaterals only (about 4 mm).
Physical groups: "bottom" (y = 0), "top" (y = 128, the moved edge), "sheet" (the surface).
"""
import os

import gmsh

HERE = os.path.dirname(os.path.abspath(__file__))
LX, LY = 380.0, 128.0


def structured(name: str, nx: int, ny: int, binary: bool = False) -> None:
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
    gmsh.write(os.path.join(HERE, name + ".msh"))
    gmsh.model.remove()


def unstructured(name: str, size: float) -> None:
    gmsh.model.add(name)
    gmsh.model.occ.addRectangle(0, 0, 0, LX, LY)
    gmsh.model.occ.synchronize()
    # Frontal-Delaunay for quads, recombined; the subdivision makes every element a
    # quadrilateral and halves the size, so mesh at twice the target.
    gmsh.option.setNumber("Mesh.Algorithm", 8)
    gmsh.option.setNumber("Mesh.RecombineAll", 1)
    gmsh.option.setNumber("Mesh.SubdivisionAlgorithm", 1)
    gmsh.option.setNumber("Mesh.MeshSizeMin", 2 * size)
    gmsh.option.setNumber("Mesh.MeshSizeMax", 2 * size)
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


if __name__ == "__main__":
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    structured("shear-10mm", 38, 13)
    structured("shear-10mm-binary", 38, 13, binary=True)
    structured("shear-4mm", 95, 32)
    unstructured("shear-unstructured-4mm", 4.0)
    gmsh.finalize()
