// The paper's flat-bottomed bin (Christakis et al. §3.1: D 0.55 m, H 0.77 m, central orifice 0.075 m) as a
// tet mesh whose physical surfaces carry the generators' patch names: wall, bottom, orifice, top.
// gmsh -3 -format msh41 paper_bin_tets.geo -setnumber lc_wall 0.02 -setnumber lc_orifice 0.005
SetFactory("OpenCASCADE");
DefineConstant[ lc_wall = 0.03, lc_orifice = 0.008 ];
R = 0.275; H = 0.77; ro = 0.0375;
Cylinder(1) = {0, 0, 0, 0, 0, H, R};
Disk(10) = {0, 0, 0, ro};
// Fragmenting with the disk makes the orifice its own bottom surface, so the patch is exact.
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
MeshSize{ PointsOf{ Volume{:}; } } = lc_wall;
MeshSize{ PointsOf{ Surface{orifice()}; } } = lc_orifice;
