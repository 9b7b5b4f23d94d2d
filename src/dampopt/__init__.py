"""dampopt: design optimisation of frequency-dependent shock absorbers.

Implements Urbaniak (2006), "A shock absorber with an integrated hydraulic-
mount decoupler". Public API:

* ``load_study(path)`` → ``Study`` (validated YAML config)
* ``optimise(study)`` / ``evaluate(study, values)`` → ``Outcome``
* ``result_dict(outcome)`` → the ``result.json`` contract
* ``MODELS``: the absorber models by config name
"""

from .models import MODELS, Model, Ports
from .report import result_dict
from .runner import Outcome, evaluate, optimise
from .study import ConfigError, Study, load_study

__all__ = ["MODELS", "Model", "Ports", "ConfigError", "Study", "load_study", "Outcome",
           "optimise", "evaluate", "result_dict"]
