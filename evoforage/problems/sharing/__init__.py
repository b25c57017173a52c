"""Memory sharing between DQN agents in a grid world: the environment of the master's thesis
"Sharing memories between DQN agents with prioritised experience replay" (four agents in an
8 × 8 grid world that send each other one replay transition a step).

* :mod:`.world`: the grid world as pure JAX functions (:class:`WorldConfig`, :class:`World`);
* :mod:`.reference`: the same rules in pure Python/numpy (:class:`ReferenceWorld`);
* :mod:`.messages`: the message shuffle (:func:`shuffle_messages`).

JAX is an optional extra (``pip install evoforage[sharing]``); nothing else in evoforage imports
this package.
"""
