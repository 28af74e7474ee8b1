grains_add_example(collision main.cpp)
