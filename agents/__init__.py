"""What a vehicle is and what it thinks: motion, sensing, learning, MJPF and abnormality."""
