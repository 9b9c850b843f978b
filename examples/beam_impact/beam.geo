// Clamped four-ply [0]4 beam (paper section 8.1, first version), plane stress
// in the x-z plane drawn here as x-y. Units mm. Assumed geometry (the paper's
// Figure 7 is not legible in our copy): span L = 80, ply thickness 0.5.
L = 80.0;      // span between the clamps
h = 0.5;       // ply thickness
lc = 0.3;      // element size (about 4000 triangles, the paper used 3800)
For i In {0:4}
  Point(1 + 2*i) = {0, i*h, 0, lc};
  Point(2 + 2*i) = {L, i*h, 0, lc};
EndFor
// horizontal lines: bottom of ply k is line 10+k
For i In {0:4}
  Line(10 + i) = {1 + 2*i, 2 + 2*i};
EndFor
// vertical lines: left 20+k, right 30+k for ply k (1..4)
For k In {1:4}
  Line(20 + k) = {1 + 2*(k-1), 1 + 2*k};
  Line(30 + k) = {2 + 2*(k-1), 2 + 2*k};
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
Mesh.Algorithm = 6;
