# grains' structure analysis of packings from LAMMPS dumps or triplet_packing's outputs (README.md).
grains_add_example(analyze_packing main.cpp)
