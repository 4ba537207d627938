// The paper's flat-bottomed bin (D 0.55 m, H 0.77 m, orifice 0.075 m) as a coarse tet mesh with
// physical surfaces named like the generators' patches (wall, bottom, orifice, top).
SetFactory("OpenCASCADE");
R = 0.275; H = 0.77; ro = 0.0375;
Cylinder(1) = {0, 0, 0, 0, 0, H, R};
Disk(10) = {0, 0, 0, ro};
// Split the bottom face so the orifice is its own surface.
BooleanFragments{ Volume{1}; Delete; }{ Surface{10}; Delete; }
eps = 1e-6;
orifice() = Surface In BoundingBox{-ro - eps, -ro - eps, -eps, ro + eps, ro + eps, eps};
bottom() = Surface In BoundingBox{-R - eps, -R - eps, -eps, R + eps, R + eps, eps};
bottom() -= {orifice()};
top() = Surface In BoundingBox{-R - eps, -R - eps, H - eps, R + eps, R + eps, H + eps};
wall() = Abs(Boundary{ Volume{:}; });
wall() -= {orifice(), bottom(), top()};
Physical Surface("wall") = {wall()};
Physical Surface("bottom") = {bottom()};
Physical Surface("orifice") = {orifice()};
Physical Surface("top") = {top()};
Physical Volume("bin") = {Volume{:}};
MeshSize{ PointsOf{ Volume{:}; } } = 0.12;
MeshSize{ PointsOf{ Surface{orifice()}; } } = 0.01;
