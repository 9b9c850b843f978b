// The plate of paper section 8.2 (Table 2): a quarter of a [90, 0, 90, 0, 90]
// T800/P2302-19 plate, 76.2 x 50.8 x 4.44 mm (units mm), the impact point at
// the origin (the plate's centre), symmetry planes x = 0 and y = 0.
//
// DE zone [0, 50] x [0, 35]: an unstructured triangulation (size hde)
// extruded through each ply in one layer: wedges, one discrete body per ply.
// FE remainder (the L-shaped rest): quad-dominant, extruded the same way:
// hexahedra (and a few wedges), one continuum body for the whole laminate,
// joined to the DE plies by transition interfaces.
hde = 1.0;
hfe = 2.6;
t = 4.44 / 5;
// DE zone
Point(1) = {0, 0, 0, hde}; Point(2) = {50, 0, 0, hde};
Point(3) = {50, 35, 0, hde}; Point(4) = {0, 35, 0, hde};
Line(1) = {1, 2}; Line(2) = {2, 3}; Line(3) = {3, 4}; Line(4) = {4, 1};
Curve Loop(1) = {1, 2, 3, 4}; Plane Surface(1) = {1};
// FE remainder: the L-shaped rest, quadrangulated (Blossom recombination,
// a few triangles remain), the size growing from hde at the DE zone to hfe
// at the outer edges; it shares the curves x = 50 and y = 35 with the DE
// zone (the body split gives each zone its own nodes there).
Point(12) = {76.2, 0, 0, hfe}; Point(13) = {76.2, 50.8, 0, hfe};
Point(14) = {0, 50.8, 0, hfe};
Line(11) = {2, 12}; Line(12) = {12, 13}; Line(13) = {13, 14}; Line(14) = {14, 4};
Curve Loop(2) = {11, 12, 13, 14, -3, -2}; Plane Surface(2) = {2};
Recombine Surface{2};
// Plies: one layer of cells each.
// (Extrude returns the top surface, the volume, then the sides: 6 entries
// for the DE rectangle, 8 for the FE hexagon.)
p1[] = Extrude {0, 0, t} { Surface{1, 2}; Layers{1}; Recombine; };
p2[] = Extrude {0, 0, t} { Surface{p1[0], p1[6]}; Layers{1}; Recombine; };
p3[] = Extrude {0, 0, t} { Surface{p2[0], p2[6]}; Layers{1}; Recombine; };
p4[] = Extrude {0, 0, t} { Surface{p3[0], p3[6]}; Layers{1}; Recombine; };
p5[] = Extrude {0, 0, t} { Surface{p4[0], p4[6]}; Layers{1}; Recombine; };
Physical Volume("de1") = {p1[1]}; Physical Volume("fe1") = {p1[7]};
Physical Volume("de2") = {p2[1]}; Physical Volume("fe2") = {p2[7]};
Physical Volume("de3") = {p3[1]}; Physical Volume("fe3") = {p3[7]};
Physical Volume("de4") = {p4[1]}; Physical Volume("fe4") = {p4[7]};
Physical Volume("de5") = {p5[1]}; Physical Volume("fe5") = {p5[7]};
e = 1e-3;
Physical Surface("sym_x") = Surface In BoundingBox {-e, -e, -e, e, 50.8 + e, 4.44 + e};
Physical Surface("sym_y") = Surface In BoundingBox {-e, -e, -e, 76.2 + e, e, 4.44 + e};
// Simply supported outer edges: the bottom edges x = 76.2 and y = 50.8.
Physical Curve("support") = {Curve In BoundingBox {76.2 - e, -e, -e, 76.2 + e, 50.8 + e, e},
                             Curve In BoundingBox {-e, 50.8 - e, -e, 76.2 + e, 50.8 + e, e}};
