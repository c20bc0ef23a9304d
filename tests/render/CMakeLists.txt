# Render tests: scene/ and plot/ add their own binaries here.
