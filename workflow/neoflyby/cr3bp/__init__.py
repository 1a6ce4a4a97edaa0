"""Three-body stage: halo orbits, departure points, approximated unstable manifolds."""
