def test_import():
    import ctopp
    assert ctopp.Problem
