// Double cantilever beam (DCB, mode I delamination) of the verification
// (docs/verification.md, tests/verification/test_delamination.cpp), drawn
// in the x-z plane of the specimen as x-y. Units mm. Read by dcb.toml:
//
//   build/bin/fdem check examples/dcb/dcb.toml
//
// Two AS4/PEEK arms of 1.5 mm on a length of 60 mm, bonded along y = 1.5;
// the width b = 25 mm is the plane-stress thickness (dcb.toml). Each arm is
// its own surface, meshed on its own with structured triangles (alternating
// diagonals): `layers` cells through the thickness, square in the lower arm,
// `upper_dx` = 1.2 times longer in the upper one, so the nodes do not match
// across the interface (the bonds tie nodes to the other arm's segments).
// The initial crack (x = 0 to 25) is not drawn: the interface is one curve
// per arm and the model marks the crack with a box of coordinates
// (interfaces.initial_crack = { x = [0, 25] }).
//
// Physical groups: "lower", "upper" (the arms), "lower_end", "upper_end"
// (the loaded arm ends, x = 0: the load blocks), "corner" (the far end of
// the lower arm's bottom, x = 60, y = 0: holds x so that the specimen
// cannot drift).
//
// Mesh: 4 cells through each arm (0.375 mm cells in the lower arm, 0.45 mm
// in the upper), 2 x (160 x 4 + 133 x 4) = 2344 triangles; the cohesive
// zone (about 1.5 mm in mode I) spans 3.4 of the upper arm's cells.
L = 60.0;       // specimen length
H = 1.5;        // arm thickness
layers = 4;     // cells through each arm
upper_dx = 1.2; // upper arm cell length / lower arm cell length
nx = Round(L / (H / layers));              // 160 cells along the lower arm
nxu = Round(L / (upper_dx * H / layers));  // 133 along the upper arm

Point(1) = {0, 0, 0};
Point(2) = {L, 0, 0};
Point(3) = {L, H, 0};
Point(4) = {0, H, 0};
Point(5) = {0, H, 0};   // the upper arm's own copy of the interface corners
Point(6) = {L, H, 0};
Point(7) = {L, 2 * H, 0};
Point(8) = {0, 2 * H, 0};

// lower arm: bottom 1, far end 2, interface 3, loaded end 4
Line(1) = {1, 2};
Line(2) = {2, 3};
Line(3) = {3, 4};
Line(4) = {4, 1};
// upper arm: interface 5, far end 6, top 7, loaded end 8
Line(5) = {5, 6};
Line(6) = {6, 7};
Line(7) = {7, 8};
Line(8) = {8, 5};
Curve Loop(1) = {1, 2, 3, 4};
Plane Surface(1) = {1};
Curve Loop(2) = {5, 6, 7, 8};
Plane Surface(2) = {2};

Transfinite Curve{1, 3} = nx + 1;
Transfinite Curve{5, 7} = nxu + 1;
Transfinite Curve{2, 4, 6, 8} = layers + 1;
Transfinite Surface{1} Alternate;
Transfinite Surface{2} Alternate;

Physical Surface("lower") = {1};
Physical Surface("upper") = {2};
Physical Curve("lower_end") = {4};
Physical Curve("upper_end") = {8};
Physical Point("corner") = {2};
