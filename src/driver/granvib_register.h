// C interface of libgranvib.so: used by lmp_granvib and by the Python module (ctypes).
#ifndef GRANVIB_REGISTER_H
#define GRANVIB_REGISTER_H

#ifdef __cplusplus
extern "C" {
#endif
// Add every GRANVIB style to the LAMMPS instance (a LAMMPS_NS::LAMMPS *, as the handle of the
// library interface / Python's lammps.lmp). Returns the number of styles registered.
int granvib_register(void *lmp);
// "kind name\n" for every GRANVIB style.
const char *granvib_style_list(void);
#ifdef __cplusplus
}
#endif

#endif
