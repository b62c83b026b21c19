// Opens FOLD files with the FOLD format's reference library and prints what it makes of them, so
// test/test_fold_interop.py can compare that with what origami_ros wrote.
// usage: node check_fold.js FILE.fold [...]   (one JSON line per file on stdout)
"use strict";
const fs = require("fs");
const FOLD = require("fold");

for (const path of process.argv.slice(2)) {
  const fold = JSON.parse(fs.readFileSync(path, "utf8"));
  const copy = FOLD.convert.deepCopy(fold);
  // faces rebuilt from the edges alone: the library's own planar-graph face tracing
  delete copy.faces_vertices;
  delete copy.faces_edges;
  FOLD.convert.edges_vertices_to_vertices_vertices_sorted(copy);
  FOLD.convert.vertices_vertices_to_faces_vertices(copy);
  const oripa = FOLD.convert.convertFromTo(FOLD.convert.deepCopy(fold), "fold", "opx");
  console.log(JSON.stringify({
    path,
    vertices: FOLD.filter.numVertices(fold),
    edges: FOLD.filter.numEdges(fold),
    faces: FOLD.filter.numFaces(fold),
    mountain: FOLD.filter.mountainEdges(fold).length,
    valley: FOLD.filter.valleyEdges(fold).length,
    boundary: FOLD.filter.boundaryEdges(fold).length,
    flat: FOLD.filter.flatEdges(fold).length,
    unassigned: FOLD.filter.unassignedEdges(fold).length,
    cut: FOLD.filter.cutEdges(fold).length,
    join: FOLD.filter.joinEdges(fold).length,
    traced_faces: copy.faces_vertices,
    oripa_lines: (oripa.match(/<object class="oripa.OriLineProxy">/g) || []).length,
  }));
}
