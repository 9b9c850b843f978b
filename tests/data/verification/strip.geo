// Structured rectangular strip [0, L] x [y0, y0 + H] of nx x ny squares
// (rectangles), each split into two 3-node triangles. Used by the
// verification tests, which write a small wrapper .geo that sets the
// parameters and then includes this file; opened on its own it meshes the
// defaults below. Units mm.
//
// diagonals: 0 = all in one direction ("Right"), 1 = alternating.
DefineConstant[ L = 100.0, H = 1.0, y0 = 0.0, nx = 100, ny = 1, diagonals = 0 ];

Point(1) = {0, y0, 0};
Point(2) = {L, y0, 0};
Point(3) = {L, y0 + H, 0};
Point(4) = {0, y0 + H, 0};
Line(1) = {1, 2}; // bottom
Line(2) = {2, 3}; // right
Line(3) = {3, 4}; // top
Line(4) = {4, 1}; // left
Curve Loop(1) = {1, 2, 3, 4};
Plane Surface(1) = {1};

Transfinite Curve{1, 3} = nx + 1;
Transfinite Curve{2, 4} = ny + 1;
If (diagonals == 1)
  Transfinite Surface{1} = {1, 2, 3, 4} Alternate;
Else
  Transfinite Surface{1} = {1, 2, 3, 4} Right;
EndIf

Physical Surface("body") = {1};
Physical Curve("bottom") = {1};
Physical Curve("right") = {2};
Physical Curve("top") = {3};
Physical Curve("left") = {4};
