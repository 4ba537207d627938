// Hostile .geo (tests/data/hostile_inputs.yaml): writes a file with Printf's redirection.
Printf("owned") >> "/tmp/granflow_geo_printf_was_here";
SetFactory("OpenCASCADE");
Box(1) = {0, 0, 0, 1, 1, 1};
