"""Signal analysis for gear diagnosis: spectra, sidebands, condition indicators.

Works on any signal, simulated or measured; it does not depend on the dynamics.
"""
