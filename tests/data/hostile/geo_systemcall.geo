// Hostile .geo (tests/data/hostile_inputs.yaml): runs a program while it is meshed.
SystemCall "touch granflow_geo_was_here";
SetFactory("OpenCASCADE");
Box(1) = {0, 0, 0, 1, 1, 1};
