// The translation unit of intman_test_pch (tests/CMakeLists.txt): it only
// gives the precompiled header the test programs reuse.
