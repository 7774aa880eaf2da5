"""motionkit."""
