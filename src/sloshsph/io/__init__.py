"""Files of the run folder (README, The run folder), in rooms:

* ``files``: atomic writes (text, npz, any file through a temporary one), fsync, jsonable;
* ``records``: the NetCDF record writer (blocks, the hidden twin, resuming);
* ``netcdf``: probes.nc, surface.nc, particles.nc (ProbeWriter, SurfaceWriter, ParticleWriter);
* ``vtk``: ParaView output (VTKSeriesWriter);
* ``runfolder``: preparing and checking the folder, summary.json, log.txt, the lock;
* ``runhandle``: reading a run folder back (RunHandle, open_run);
* ``checkpoint``: checkpoint.npz and failed_state.npz.

io may be imported by the driver; it imports neither the driver nor the model.
"""
