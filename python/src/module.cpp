// The compiled module transgesture._transgesture (re-exported by transgesture/__init__.py).
// Every transgesture::Error becomes transgesture.Error (a RuntimeError) with the library's
// message; argument mistakes caught here are TypeError / ValueError.
#include "common.hpp"

#include "transgesture/error.hpp"
#include "transgesture/version.hpp"

PYBIND11_MODULE(_transgesture, m) {
  m.doc() = "transgesture: co-speech gestures (BVH) from speech audio";
  pybind11::register_exception<transgesture::Error>(m, "Error", PyExc_RuntimeError);
  m.attr("__version__") = TRANSGESTURE_VERSION;
  tgpy::bind_generator(m);
  tgpy::bind_motion(m);
  tgpy::bind_metrics(m);
}
