"""Building blocks shared by every Optimus policy: encoders, transformer, GMM, schedules."""
