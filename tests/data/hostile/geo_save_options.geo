// Hostile .geo (tests/data/hostile_inputs.yaml): asks gmsh to save its options file on exit.
General.SaveOptions = 1;
SetFactory("OpenCASCADE");
Box(1) = {0, 0, 0, 1, 1, 1};
