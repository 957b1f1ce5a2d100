import pytest

import trackmpc


def test_version_and_status():
    assert trackmpc.__version__.count(".") == 2
    assert trackmpc.to_string(trackmpc.Status.Optimal) == "optimal"
    assert trackmpc.Status.PrimalInfeasible.text == "primal infeasible"
    assert trackmpc.is_success(trackmpc.Status.Ok)


def test_exception_hierarchy():
    assert issubclass(trackmpc.InvalidArgument, trackmpc.Error)
    assert issubclass(trackmpc.InvalidArgument, ValueError)
    assert issubclass(trackmpc.NumericalError, trackmpc.Error)
    with pytest.raises(trackmpc.Error):
        raise trackmpc.InvalidArgument("A: expected a 2x2 matrix, got 2x3")


def test_working_status():
    assert trackmpc.Status.Working.text == "working"
    assert not trackmpc.is_success(trackmpc.Status.Working)
