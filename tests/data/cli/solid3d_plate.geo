// A 20 x 10 x 2 mm plate of two 1 mm plies (fibres at 0 and 90 degrees), as
// a mixed 3D mesh: the part x < 15 is triangulated, the part x > 15 a
// transfinite quadrangulation; both are extruded through each ply in one
// layer with Recombine, so the cells are wedges (x < 15) and hexahedra
// (x > 15). Groups: the plies (volumes), the clamped face x = 0, the top face
// z = 2 and, for the bad-input tests, the union of the clamp and the top
// (not planar).
h = 2.5;
Point(1) = {0, 0, 0, h}; Point(2) = {15, 0, 0, h}; Point(3) = {20, 0, 0, h};
Point(4) = {20, 10, 0, h}; Point(5) = {15, 10, 0, h}; Point(6) = {0, 10, 0, h};
Line(1) = {1, 2}; Line(2) = {2, 5}; Line(3) = {5, 6}; Line(4) = {6, 1};
Line(5) = {2, 3}; Line(6) = {3, 4}; Line(7) = {4, 5};
Curve Loop(1) = {1, 2, 3, 4}; Plane Surface(1) = {1};
Curve Loop(2) = {5, 6, 7, -2}; Plane Surface(2) = {2};
Transfinite Curve{2, 6} = 5; Transfinite Curve{5, 7} = 3;
Transfinite Surface{2}; Recombine Surface{2};
lo[] = Extrude {0, 0, 1} { Surface{1, 2}; Layers{1}; Recombine; };
// lo[0] top of surface 1, lo[1] its volume, lo[2..5] its sides; lo[6] top
// of surface 2, lo[7] its volume, lo[8..11] its sides.
hi[] = Extrude {0, 0, 1} { Surface{lo[0], lo[6]}; Layers{1}; Recombine; };
Physical Volume("ply0") = {lo[1], lo[7]};
Physical Volume("ply90") = {hi[1], hi[7]};
Physical Surface("clamp") = Surface In BoundingBox {-0.01, -0.01, -0.01, 0.01, 10.01, 2.01};
Physical Surface("top") = Surface In BoundingBox {-0.01, -0.01, 1.99, 20.01, 10.01, 2.01};
Physical Surface("clamp_and_top") = {Surface In BoundingBox {-0.01, -0.01, -0.01, 0.01, 10.01, 2.01},
                                     Surface In BoundingBox {-0.01, -0.01, 1.99, 20.01, 10.01, 2.01}};
