"""Adapters that plug safb's laws into other simulators (``safb.integrations.rotorpy``)."""
