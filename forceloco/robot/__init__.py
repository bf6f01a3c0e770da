"""Robot model: the Go1's facts (`go1`) and its MuJoCo models (`model`)."""
