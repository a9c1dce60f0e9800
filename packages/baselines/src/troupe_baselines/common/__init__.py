"""The parts every algorithm shares: env adapter, buffers, networks, mixers, the base class."""
