// A conical mass-flow hopper: a cylinder (diameter 2 R, height H_cyl) over a cone (height H_cone)
// down to a circular outlet (diameter 2 r_o) at the bottom, z = 0. The cone's half-angle to the
// vertical is atan((R - r_o) / H_cone): 18.7 deg at the defaults (the case file checks it against
// Jenike's mass-flow limit).
// Physical surfaces carry the bin patch names: wall (cone and cylinder), orifice (the whole cone
// bottom: the outlet), top. Physical volume: hopper.
//
// The mesh is built for the kinematic bin model, which needs cells in vertical columns (each cell
// has one neighbour across a roughly horizontal face above and below it). It is a structured
// O-grid of hexahedra (a core square plus four ring blocks) whose node layers lie in horizontal
// planes: in the cone the layer at height z is the outlet's O-grid scaled by r(z) / r_o, so each
// column of cells is a straight ray through the cone's virtual apex and the columns converge on
// the outlet like the radial flow of mass-flow hopper theory; in the cylinder the columns are
// vertical. All five blocks are transfinite with the same node counts per level, so every
// horizontal face is planar (all its nodes have the layer's z) and every side face is a planar
// trapezoid.
//
// Mesh by hand (granflow does this itself for `mesh: {type: gmsh, file: ....geo}`):
//   gmsh -3 -format msh41 conical_hopper.geo -o conical_hopper.msh -setnumber n_cone 24
DefineConstant[
  R = 0.275,          // cylinder radius [m]
  r_o = 0.0375,       // outlet radius [m]
  H_cone = 0.7,       // height of the cone [m]
  H_cyl = 0.5,        // height of the cylindrical section [m]
  core = 0.5,         // core square's corners at core * r (0 < core < 1)
  n_core = 8,         // cells along a side of the core square (and per quarter circle)
  n_ring = 8,         // radial cells from the core square to the wall
  n_cone = 24,        // cell layers in the cone
  n_cyl = 16          // cell layers in the cylinder
];
If (r_o <= 0 || R <= r_o || H_cone <= 0 || H_cyl < 0 || core <= 0 || core >= 1)
  Error("conical_hopper.geo: need 0 < r_o < R, H_cone > 0, H_cyl >= 0, 0 < core < 1");
  Abort;
EndIf
If (n_core < 1 || n_ring < 1 || n_cone < 1 || (H_cyl > 0 && n_cyl < 1))
  Error("conical_hopper.geo: n_core, n_ring, n_cone (and n_cyl when H_cyl > 0) must be >= 1");
  Abort;
EndIf

Printf("conical_hopper.geo: cone half-angle %g deg, total height %g m", Atan((R - r_o) / H_cone) * 180 / Pi, H_cone + H_cyl);
// Levels: the outlet, the top of the cone, the top of the cylinder (if any).
nlev = (H_cyl > 0) ? 3 : 2;
lev_z[] = {0, H_cone, H_cone + H_cyl};
lev_r[] = {r_o, R, R};
lev_n[] = {n_cone, n_cyl};

// Per level l: centre O, core-square corners S[4 l + i] and circle points C[4 l + i] at the
// angles -45 + 90 i deg; square sides Ls, arcs Lc, radial lines Lr; square and ring surfaces.
For l In {0 : nlev - 1}
  z = lev_z[l];
  r = lev_r[l];
  O[l] = newp; Point(O[l]) = {0, 0, z};
  For i In {0 : 3}
    t = -Pi / 4 + i * Pi / 2;
    S[4 * l + i] = newp; Point(S[4 * l + i]) = {core * r * Cos(t), core * r * Sin(t), z};
    C[4 * l + i] = newp; Point(C[4 * l + i]) = {r * Cos(t), r * Sin(t), z};
  EndFor
  For i In {0 : 3}
    j = (i + 1) % 4;
    Ls[4 * l + i] = newl; Line(Ls[4 * l + i]) = {S[4 * l + i], S[4 * l + j]};
    Lc[4 * l + i] = newl; Circle(Lc[4 * l + i]) = {C[4 * l + i], O[l], C[4 * l + j]};
    Lr[4 * l + i] = newl; Line(Lr[4 * l + i]) = {S[4 * l + i], C[4 * l + i]};
  EndFor
  ll = newll; Curve Loop(ll) = {Ls[4 * l], Ls[4 * l + 1], Ls[4 * l + 2], Ls[4 * l + 3]};
  Sq[l] = news; Plane Surface(Sq[l]) = {ll};
  For i In {0 : 3}
    j = (i + 1) % 4;
    ll = newll; Curve Loop(ll) = {Lr[4 * l + i], Lc[4 * l + i], -Lr[4 * l + j], -Ls[4 * l + i]};
    Rg[4 * l + i] = news; Plane Surface(Rg[4 * l + i]) = {ll};
  EndFor
  Transfinite Curve{Ls[{4 * l : 4 * l + 3}], Lc[{4 * l : 4 * l + 3}]} = n_core + 1;
  Transfinite Curve{Lr[{4 * l : 4 * l + 3}]} = n_ring + 1;
EndFor

// Between levels l and l + 1: the lines joining corresponding points, the side surfaces and the
// five volumes.
wall_s[] = {};
vols[] = {};
For l In {0 : nlev - 2}
  For i In {0 : 3}
    Vs[4 * l + i] = newl; Line(Vs[4 * l + i]) = {S[4 * l + i], S[4 * (l + 1) + i]};
    Vc[4 * l + i] = newl; Line(Vc[4 * l + i]) = {C[4 * l + i], C[4 * (l + 1) + i]};
  EndFor
  Transfinite Curve{Vs[{4 * l : 4 * l + 3}], Vc[{4 * l : 4 * l + 3}]} = lev_n[l] + 1;
  For i In {0 : 3}
    j = (i + 1) % 4;
    a = 4 * l + i; b = 4 * l + j; au = 4 * (l + 1) + i;
    ll = newll; Curve Loop(ll) = {Ls[a], Vs[b], -Ls[au], -Vs[a]};
    Fs[a] = news; Surface(Fs[a]) = {ll};
    ll = newll; Curve Loop(ll) = {Lr[a], Vc[a], -Lr[au], -Vs[a]};
    Fr[a] = news; Surface(Fr[a]) = {ll};
    ll = newll; Curve Loop(ll) = {Lc[a], Vc[b], -Lc[au], -Vc[a]};
    Fw[a] = news; Surface(Fw[a]) = {ll};
    wall_s[] += {Fw[a]};
  EndFor
  sl = newsl; Surface Loop(sl) = {Sq[l], Sq[l + 1], Fs[{4 * l : 4 * l + 3}]};
  v = newv; Volume(v) = {sl};
  vols[] += {v};
  For i In {0 : 3}
    j = (i + 1) % 4;
    a = 4 * l + i; b = 4 * l + j;
    sl = newsl; Surface Loop(sl) = {Rg[a], Rg[4 * (l + 1) + i], Fs[a], Fr[a], Fr[b], Fw[a]};
    v = newv; Volume(v) = {sl};
    vols[] += {v};
  EndFor
EndFor

Transfinite Surface{:};
Recombine Surface{:};
Transfinite Volume{vols[]};

Physical Surface("wall") = {wall_s[]};
Physical Surface("orifice") = {Sq[0], Rg[{0 : 3}]};
Physical Surface("top") = {Sq[nlev - 1], Rg[{4 * (nlev - 1) : 4 * (nlev - 1) + 3}]};
Physical Volume("hopper") = {vols[]};
