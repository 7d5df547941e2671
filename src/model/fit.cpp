#include "rtw/qcar.hpp"
