"""IEEE 802.11p MAC/PHY: PHY timing, EDCA stations, the shared medium and the frame log."""
