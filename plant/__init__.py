"""The plant: quarter car (body, wheel, spring, damper, tire) and the road profile."""
