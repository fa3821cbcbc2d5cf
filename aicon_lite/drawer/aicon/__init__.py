"""The drawer's AICON network (paper §V-A/B, fig. 4) and its controller.

Modules: ``params`` (every constant, one type), ``geometry`` (poses, the bar in the
camera), ``estimators`` (robust Gaussian updates), ``components`` (the network's
functions), ``network`` (the declaration), ``adapters`` (observation -> sensed inputs),
``controller`` (estimate, decide, descend).
"""
