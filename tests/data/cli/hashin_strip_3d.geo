// A 10 mm x 2 mm x 1 mm strip of one ply: one layer of wedges, the
// triangles of the xy plane (a structured mesh of 0.5 mm: edges along x,
// y and the diagonals) extruded along +z (the 3D splitting scheme's
// plies), for the 3D Hashin model of the CLI tests (hashin_3d.toml).
lc = 0.5;
Point(1) = {0, 0, 0, lc};
Point(2) = {10, 0, 0, lc};
Point(3) = {10, 2, 0, lc};
Point(4) = {0, 2, 0, lc};
Line(1) = {1, 2};
Line(2) = {2, 3};
Line(3) = {3, 4};
Line(4) = {4, 1};
Curve Loop(1) = {1, 2, 3, 4};
Plane Surface(1) = {1};
Transfinite Curve{1, 3} = 21;
Transfinite Curve{2, 4} = 5;
Transfinite Surface{1};
out[] = Extrude {0, 0, 1} { Surface{1}; Layers{1}; Recombine; };
Physical Volume("ply") = {out[1]};
Physical Surface("right") = {out[3]};
Physical Surface("left") = {out[5]};
