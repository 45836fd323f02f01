"""The command line's bad-input contract, shared by the CLI tests."""

from jgear.cli import main


def bad_input(capsys, argv, *expected):
    """Exit 2, exactly one line on stderr holding every expected piece, no traceback."""
    code = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("jgear: error: "), err
    for piece in expected:
        assert piece in err, (piece, err)
    return err
