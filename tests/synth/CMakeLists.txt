# CGAL in the tests: the point-to-mesh distances (AABB closest point) check the ray caster
# independently.
tasc_test(NAME synth DEPS tasc::synth CGAL::CGAL)
