// Two plies of 10 x 1 mm, meshed conformingly; the model separates them.
Point(1) = {0, 0, 0, 0.5}; Point(2) = {10, 0, 0, 0.5}; Point(3) = {10, 1, 0, 0.5};
Point(4) = {0, 1, 0, 0.5}; Point(5) = {10, 2, 0, 0.5}; Point(6) = {0, 2, 0, 0.5};
Point(7) = {3, 1, 0, 0.5};
Line(1) = {1, 2}; Line(2) = {2, 3}; Line(3) = {3, 7}; Line(8) = {7, 4}; Line(4) = {4, 1};
Line(5) = {3, 5}; Line(6) = {5, 6}; Line(7) = {6, 4};
Curve Loop(1) = {1, 2, 3, 8, 4}; Plane Surface(1) = {1};
Curve Loop(2) = {-8, -3, 5, 6, 7}; Plane Surface(2) = {2};
Physical Surface("lower") = {1}; Physical Surface("upper") = {2};
Physical Curve("left") = {4, 7}; Physical Curve("crack") = {8};
Physical Curve("bottom") = {1};
