// Two separate plies with a 0.1 mm gap between them.
Point(1) = {0, 0, 0, 0.5}; Point(2) = {10, 0, 0, 0.5}; Point(3) = {10, 1, 0, 0.5};
Point(4) = {0, 1, 0, 0.5}; Point(5) = {10, 1.1, 0, 0.5}; Point(6) = {10, 2.1, 0, 0.5};
Point(7) = {0, 2.1, 0, 0.5}; Point(8) = {0, 1.1, 0, 0.5};
Line(1) = {1, 2}; Line(2) = {2, 3}; Line(3) = {3, 4}; Line(4) = {4, 1};
Line(5) = {8, 5}; Line(6) = {5, 6}; Line(7) = {6, 7}; Line(8) = {7, 8};
Curve Loop(1) = {1, 2, 3, 4}; Plane Surface(1) = {1};
Curve Loop(2) = {5, 6, 7, 8}; Plane Surface(2) = {2};
Physical Surface("lower") = {1}; Physical Surface("upper") = {2};
Physical Curve("left") = {4, 8};
