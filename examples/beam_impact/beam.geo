// Clamped four-ply [0]4 beam with an initial interlaminar crack (paper
// section 8.1), plane stress in the x-z plane drawn here as x-y. Units mm.
// Assumed geometry (the paper's Figure 7 is not legible in our copy):
// span L = 80, four plies of 0.5 mm, an initial crack between the lowest
// two plies from x = 30 to x = 50 (centred under the impact).
L = 80.0;      // span between the clamps
h = 0.5;       // ply thickness
lc = 0.3;      // element size (about 4300 triangles, the paper used 3800)
c0 = 30.0;     // initial crack from x = c0 ...
c1 = 50.0;     // ... to x = c1, on the interface y = h
For i In {0:4}
  Point(1 + 2*i) = {0, i*h, 0, lc};
  Point(2 + 2*i) = {L, i*h, 0, lc};
EndFor
Point(20) = {c0, h, 0, lc};
Point(21) = {c1, h, 0, lc};
// horizontal lines: bottom of ply k is line 10+k-1; the interface y = h is
// split into 11 (0..c0), 15 (c0..c1, the crack), 16 (c1..L)
Line(10) = {1, 2};
Line(11) = {3, 20};
Line(15) = {20, 21};
Line(16) = {21, 4};
For i In {2:4}
  Line(10 + i) = {1 + 2*i, 2 + 2*i};
EndFor
// vertical lines: left 20+k, right 30+k for ply k (1..4)
For k In {1:4}
  Line(20 + k) = {1 + 2*(k-1), 1 + 2*k};
  Line(30 + k) = {2 + 2*(k-1), 2 + 2*k};
EndFor
Curve Loop(41) = {10, 31, -16, -15, -11, -21};
Plane Surface(51) = {41};
Curve Loop(42) = {11, 15, 16, 32, -12, -22};
Plane Surface(52) = {42};
For k In {3:4}
  Curve Loop(40 + k) = {10 + k - 1, 30 + k, -(10 + k), -(20 + k)};
  Plane Surface(50 + k) = {40 + k};
EndFor
Physical Surface("ply1") = {51};
Physical Surface("ply2") = {52};
Physical Surface("ply3") = {53};
Physical Surface("ply4") = {54};
Physical Curve("left") = {21, 22, 23, 24};
Physical Curve("right") = {31, 32, 33, 34};
Physical Curve("top") = {14};
Physical Curve("crack") = {15};
Mesh.Algorithm = 6;
