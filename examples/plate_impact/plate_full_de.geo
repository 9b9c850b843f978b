// The plate of paper section 8.2 (Table 2), full discrete element variant
// of plate.geo: a quarter of a [90, 0, 90, 0, 90] T800/P2302-19 plate,
// 76.2 x 50.8 x 4.44 mm (units mm), the impact point at the origin (the
// plate's centre), symmetry planes x = 0 and y = 0.
//
// DE zone: the whole quarter [0, 76.2] x [0, 50.8], an unstructured
// triangulation (size hde, as in plate.geo's DE zone) extruded through each
// ply in one layer: wedges, one discrete body per ply. No FE remainder and
// so no transition interfaces (plate_full_de.toml).
hde = 1.0;
t = 4.44 / 5;
// DE zone: the whole quarter plate.
Point(1) = {0, 0, 0, hde}; Point(2) = {76.2, 0, 0, hde};
Point(3) = {76.2, 50.8, 0, hde}; Point(4) = {0, 50.8, 0, hde};
Line(1) = {1, 2}; Line(2) = {2, 3}; Line(3) = {3, 4}; Line(4) = {4, 1};
Curve Loop(1) = {1, 2, 3, 4}; Plane Surface(1) = {1};
// Plies: one layer of cells each.
// (Extrude returns the top surface, the volume, then the 4 sides.)
p1[] = Extrude {0, 0, t} { Surface{1}; Layers{1}; Recombine; };
p2[] = Extrude {0, 0, t} { Surface{p1[0]}; Layers{1}; Recombine; };
p3[] = Extrude {0, 0, t} { Surface{p2[0]}; Layers{1}; Recombine; };
p4[] = Extrude {0, 0, t} { Surface{p3[0]}; Layers{1}; Recombine; };
p5[] = Extrude {0, 0, t} { Surface{p4[0]}; Layers{1}; Recombine; };
Physical Volume("de1") = {p1[1]};
Physical Volume("de2") = {p2[1]};
Physical Volume("de3") = {p3[1]};
Physical Volume("de4") = {p4[1]};
Physical Volume("de5") = {p5[1]};
e = 1e-3;
Physical Surface("sym_x") = Surface In BoundingBox {-e, -e, -e, e, 50.8 + e, 4.44 + e};
Physical Surface("sym_y") = Surface In BoundingBox {-e, -e, -e, 76.2 + e, e, 4.44 + e};
// Simply supported outer edges: the bottom edges x = 76.2 and y = 50.8.
Physical Curve("support") = {Curve In BoundingBox {76.2 - e, -e, -e, 76.2 + e, 50.8 + e, e},
                             Curve In BoundingBox {-e, 50.8 - e, -e, 76.2 + e, 50.8 + e, e}};
