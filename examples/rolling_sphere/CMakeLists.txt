grains_add_example(rolling_sphere main.cpp)
