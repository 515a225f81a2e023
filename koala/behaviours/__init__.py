"""Behaviours as specs: :mod:`koala.behaviours.spec` reads a behaviour file into a frozen ``Behaviour``;
:mod:`koala.behaviours.policy` binds one to a map as the control loop's ``BehaviourPolicy``."""
