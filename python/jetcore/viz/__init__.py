"""Figures, on matplotlib's object API with the Agg canvas only (no pyplot, no global backend
switch, so they work headless, in threads and next to a notebook's own backend): every function
returns the ``Figure`` and, given a path, writes it.

- :mod:`.canvas`: a new figure, saving;
- :mod:`.charts`: the injected-mass chart, gas pulses, a jet shot, the bouncing ball;
- :mod:`.fits`: a model against measurements, diagnosis panels, before / after an effect.
"""
