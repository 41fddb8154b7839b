"""Writers for tools outside the project: BVH with joint rotations, Kinect-25 CSV, stick-figure video."""
