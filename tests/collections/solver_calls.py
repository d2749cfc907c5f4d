"""Which pairs the distance solver is asked for: tests that resume from a cache count them."""


def solved_pairs(monkeypatch) -> list:
    """From now on, the ``(i, j)`` pairs handed to the solver (``jobs=1`` solves in this
    process), in order; the solves themselves still run."""
    from morph_app.collections import distances as distances_module

    real = distances_module.solve_pairs
    solved = []

    def counting(problem, chunk, cancel):
        solved.extend(chunk)
        return real(problem, chunk, cancel)

    monkeypatch.setattr(distances_module, "solve_pairs", counting)
    return solved
