// Unit cube [0,1]^3 as three volumes so that one small file holds every cell shape granflow
// reads: hexes (x < 0.5) and prisms (x > 0.5) from an extruded bottom layer, tets and pyramids
// (where the tets meet the hexes' quad tops) in the upper part.
SetFactory("Built-in");
h = 0.34;
Point(1) = {0, 0, 0, h}; Point(2) = {0.5, 0, 0, h}; Point(3) = {1, 0, 0, h};
Point(4) = {1, 1, 0, h}; Point(5) = {0.5, 1, 0, h}; Point(6) = {0, 1, 0, h};
Line(1) = {1, 2}; Line(2) = {2, 5}; Line(3) = {5, 6}; Line(4) = {6, 1};
Line(5) = {2, 3}; Line(6) = {3, 4}; Line(7) = {4, 5};
Curve Loop(1) = {1, 2, 3, 4}; Plane Surface(1) = {1};
Curve Loop(2) = {5, 6, 7, -2}; Plane Surface(2) = {2};
Transfinite Curve{1, 2, 3, 4} = 3;
Transfinite Surface{1};
Recombine Surface{1};
lower[] = Extrude {0, 0, 0.4} { Surface{1, 2}; Layers{2}; Recombine; };
// The upper part: the same footprint extruded as geometry only, meshed freely with tets.
upper[] = Extrude {0, 0, 0.6} { Surface{lower[0], lower[6]}; };
Physical Surface("bottom") = {1, 2};
Physical Surface("top") = {upper[0], upper[6]};
Physical Surface("sides") = {lower[2], lower[4], lower[5], lower[8], lower[9], lower[10],
                             upper[2], upper[4], upper[5], upper[8], upper[9], upper[10]};
Physical Volume("hexes") = {lower[1]};
Physical Volume("prisms") = {lower[7]};
Physical Volume("tets") = {upper[1], upper[7]};
