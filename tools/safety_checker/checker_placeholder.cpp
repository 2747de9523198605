int intman_checker_placeholder() { return 0; }
