"""quadseek on a Ray cluster: ``python -m quadseek.ray sweep|experiment-ued …``.

- :mod:`quadseek.ray.sweep`: a Ray Tune search over training flags, trained in chunks so
  that ASHA can stop trials early on the grid's success factor.
- :mod:`quadseek.ray.fanout`: the runs of ``quadseek experiment ued`` as Ray tasks on
  whatever cluster ``ray.init(address=…)`` reaches, their files gathered on the driver (no
  shared filesystem), then the same ``report.md``.

Ray is an optional dependency (``pip install "ray[tune]"``).
"""
