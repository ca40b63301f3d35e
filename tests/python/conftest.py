def pytest_configure(config):
    config.addinivalue_line("markers", "bridge_speed(x): run this test's bridge at --speed x")
