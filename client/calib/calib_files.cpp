#include "calib/calib_files.hpp"

#include <opencv2/calib3d.hpp>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include <sys/stat.h>
#include <unistd.h>

namespace tars::calib
{

namespace
{

std::string numbers(const cv::Mat &m)
{
    std::string s;
    char buf[40];
    for (int r = 0; r < m.rows; ++r)
        for (int c = 0; c < m.cols; ++c) {
            std::snprintf(buf, sizeof buf, "%s%.10g", (r || c) ? ", " : "", m.at<double>(r, c));
            s += buf;
        }
    return s;
}

std::string matrix(const std::string &key, const cv::Mat &m)
{
    return key + ":\n  rows: " + std::to_string(m.rows) + "\n  cols: " + std::to_string(m.cols) +
           "\n  data: [" + numbers(m) + "]\n";
}

std::string commented(const std::string &c)
{
    std::string out, line;
    std::istringstream in(c);
    while (std::getline(in, line))
        out += "# " + line + "\n";
    return out;
}

std::string dir_of(const std::string &p)
{
    std::string s = p;
    while (s.size() > 1 && s.back() == '/')
        s.pop_back();
    size_t k = s.find_last_of('/');
    return k == std::string::npos ? "." : (k == 0 ? "/" : s.substr(0, k));
}

} // namespace

std::string camera_info_yaml(const CameraInfo &c, const std::string &comment)
{
    cv::Mat K, D, R, P;
    c.K.convertTo(K, CV_64F);
    c.D.reshape(1, 1).convertTo(D, CV_64F);
    R = c.R.empty() ? cv::Mat::eye(3, 3, CV_64F) : c.R;
    if (c.P.empty()) {
        P = cv::Mat::zeros(3, 4, CV_64F);
        K.copyTo(P.colRange(0, 3));
    } else {
        P = c.P;
    }
    std::string s = commented(comment);
    s += "image_width: " + std::to_string(c.width) + "\n";
    s += "image_height: " + std::to_string(c.height) + "\n";
    s += "camera_name: " + c.name + "\n";
    s += matrix("camera_matrix", K);
    s += "distortion_model: plumb_bob\n";
    s += matrix("distortion_coefficients", D);
    s += matrix("rectification_matrix", R);
    s += matrix("projection_matrix", P);
    return s;
}

std::string transform_yaml(const std::string &key, const Eigen::Isometry3d &T,
                           const std::string &comment)
{
    cv::Mat m(4, 4, CV_64F);
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c)
            m.at<double>(r, c) = T.matrix()(r, c);
    m.at<double>(3, 0) = m.at<double>(3, 1) = m.at<double>(3, 2) = 0;
    m.at<double>(3, 3) = 1;
    return commented(comment) + key + ":\n  rows: 4\n  cols: 4\n  data: [" + numbers(m) + "]\n";
}

Eigen::Isometry3d to_isometry(const cv::Mat &R, const cv::Mat &t)
{
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    cv::Mat R64, t64;
    R.convertTo(R64, CV_64F);
    t.reshape(1, 3).convertTo(t64, CV_64F);
    if (R64.total() == 3) {
        cv::Mat Rm;
        cv::Rodrigues(R64, Rm);
        R64 = Rm;
    }
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c)
            T.linear()(r, c) = R64.at<double>(r, c);
        T.translation()(r) = t64.at<double>(r);
    }
    return T;
}

OutputDir::OutputDir(const std::string &out_dir) : out_(out_dir)
{
    std::string tmpl = dir_of(out_dir) + "/.tars-calib-XXXXXX";
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    if (::mkdtemp(buf.data()))
        tmp_ = buf.data();
    else
        make_err_ =
            dir_of(out_dir) + ": cannot create a temporary directory: " + std::strerror(errno);
}

OutputDir::~OutputDir()
{
    if (tmp_.empty())
        return;
    for (const std::string &n : names_)
        ::unlink(path(n).c_str());
    ::rmdir(tmp_.c_str());
}

bool OutputDir::ok(std::string *err) const
{
    if (!tmp_.empty())
        return true;
    *err = make_err_;
    return false;
}

std::string OutputDir::path(const std::string &name) const
{
    return tmp_ + "/" + name;
}

bool OutputDir::add(const std::string &name, const std::string &contents, std::string *err)
{
    if (!ok(err))
        return false;
    std::ofstream f(path(name), std::ios::binary);
    f << contents;
    f.close();
    if (!f) {
        *err = path(name) + ": write failed: " + std::strerror(errno);
        return false;
    }
    names_.push_back(name);
    return true;
}

bool OutputDir::commit(std::string *err)
{
    if (!ok(err))
        return false;
    struct stat st;
    if (::stat(out_.c_str(), &st) != 0) {
        // The usual case: the whole directory appears at once.
        if (::rename(tmp_.c_str(), out_.c_str()) == 0) {
            ::chmod(out_.c_str(), 0755);
            tmp_.clear();
            return true;
        }
        *err = out_ + ": " + std::strerror(errno);
        return false;
    }
    if (!S_ISDIR(st.st_mode)) {
        *err = out_ + ": exists and is not a directory";
        return false;
    }
    // An existing directory: every file is complete before it is renamed in.
    for (const std::string &n : names_) {
        std::string dst = out_ + "/" + n;
        if (::rename(path(n).c_str(), dst.c_str()) != 0) {
            *err = dst + ": " + std::strerror(errno);
            return false;
        }
    }
    names_.clear();
    return true;
}

std::string json_str(const std::string &s)
{
    std::string o = "\"";
    for (char ch : s) {
        if (ch == '"' || ch == '\\')
            o += '\\', o += ch;
        else if (static_cast<unsigned char>(ch) < 0x20) {
            char b[8];
            std::snprintf(b, sizeof b, "\\u%04x", ch);
            o += b;
        } else
            o += ch;
    }
    return o + "\"";
}

} // namespace tars::calib
