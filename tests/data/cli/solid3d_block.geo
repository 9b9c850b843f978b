// Half of a cube dropped on a slab, as two volumes of tetrahedra: the slab
// 0 < x < 10, -5 < y < 5, 0 < z < 2 and the half cube 0 < x < 2, -2 < y < 2,
// 2.1 < z < 6.1 (0.1 mm above it). The plane x = 0 is a symmetry plane.
SetFactory("OpenCASCADE");
Box(1) = {0, -5, 0, 10, 10, 2};
Box(2) = {0, -2, 2.1, 2, 4, 4};
Mesh.CharacteristicLengthMax = 2.0;
Physical Volume("slab") = {1};
Physical Volume("cube") = {2};
Physical Surface("sym") = Surface In BoundingBox {-0.01, -5.01, -0.01, 0.01, 5.01, 6.11};
Physical Surface("bottom") = Surface In BoundingBox {-0.01, -5.01, -0.01, 10.01, 5.01, 0.01};
