"""The physics around an absorber model: quarter-car frequency responses and
their metrics, ride and road holding on an ISO 8608 road, the nonlinear and
semi-active orifice, time-domain simulation of the root equations (the damper
dynamometer), physical sizing of a design, and parameter sensitivity of a
study's responses (which needs the study, so it sits in the optimise layer)."""
