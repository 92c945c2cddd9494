"""The pure controller core: numpy only, nothing of SUMO, files or plots."""
