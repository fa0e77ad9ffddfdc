"""Cooperative pursuit on the Robotarium as a gutlab domain (PURSUIT-BRIEF.md): a package of
its own, registered through entry points (``gutlab.domain``, ``gutlab.method``,
``gutlab.conf``); nothing of it lives in gutlab."""
