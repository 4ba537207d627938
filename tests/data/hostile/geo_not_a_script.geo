secret-token-in-a-geo: this is not a Gmsh script
