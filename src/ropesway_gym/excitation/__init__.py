"""What moves the rope: the building's first mode under wind and ground motion, the wind spectra, the FEMA P695 records,
and the named scenarios that draw an episode's start and excitation.
"""
