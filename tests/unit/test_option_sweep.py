"""benchmarks/option_sweep.py's table: the defaults' row first, losses against it."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="module")
def sweep(load_script):
    return load_script("benchmarks/option_sweep.py")


def test_table_counts_iterations_and_losses_against_the_defaults(sweep):
    defaults = {"A": ("CONVERGED", 10, 2.0, 1.0, 2, 0.1),
                "B": ("CONVERGED", 20, 4.0, 2.0, 3, 0.2)}
    variant = {"A": ("CONVERGED", 12, 1.99, 1.5, 1, 0.05), "B": ("STALLED", 5, 4.2, 0.5, 0, 0.0)}
    lines = sweep.table([({}, defaults), ({"grow": 3.0}, variant)]).splitlines()
    assert lines[0].startswith("| variant | A | B | total |")
    assert lines[2] == "| `defaults` | 10 | 20 | 30 | - | +0.000 % | 3.0 | 5 (0.30) |"
    # A lost 0.5 % of its objective, B gained; B did not converge
    assert lines[3] == ('| `{"grow": 3.0}` | 12 | 5 | 17 | B STALLED | +0.500 % | 2.0 | '
                        '1 (0.05) |')


def test_every_default_variant_names_real_options(sweep):
    from problems.rizvi2012.study import STUDY_OPTIONS

    for overrides in sweep.VARIANTS:
        STUDY_OPTIONS.replace(**overrides)  # raises on an unknown option or a bad value
