# CGAL (AABB-tree ray casting) stays inside synth's .cpp files.
tasc_module(NAME synth DEPS tasc::scene tasc::robot PRIVATE_DEPS CGAL::CGAL)
